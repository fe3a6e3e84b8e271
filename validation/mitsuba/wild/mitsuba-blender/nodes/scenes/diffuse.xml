<scene version="2.1.0">

<shape type="sphere">
    <ref id="bsdf" name="bsdf"/>
</shape>

<bsdf type="diffuse" id="bsdf">
    <rgb name="reflectance" value="0.2, 0.25, 0.7"/>
</bsdf>

</scene>
