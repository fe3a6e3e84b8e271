<scene version="2.1.0">

<shape type="sphere">
    <ref id="bsdf" name="bsdf"/>
</shape>

<bsdf type="twosided" id="bsdf">
    <bsdf type="diffuse"/>
    <bsdf type="dielectric"/>
</bsdf>

</scene>
