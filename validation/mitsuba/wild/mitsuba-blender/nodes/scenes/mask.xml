<scene version="2.1.0">

<shape type="sphere">
    <ref id="bsdf" name="bsdf"/>
</shape>

<bsdf type="mask" id="bsdf">
    <float name="opacity" value="0.4"/>
    <bsdf type="diffuse"/>
</bsdf>

</scene>
