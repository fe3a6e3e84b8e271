<scene version="2.1.0">

<shape type="sphere">
    <ref id="bsdf" name="bsdf"/>
</shape>

<bsdf type="blendbsdf" id="bsdf">
    <float name="weight" value="0.4"/>
    <bsdf type="diffuse"/>
    <bsdf type="dielectric"/>
</bsdf>

</scene>
