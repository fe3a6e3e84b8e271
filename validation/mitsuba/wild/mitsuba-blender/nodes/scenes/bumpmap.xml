<scene version="2.1.0">

<shape type="sphere">
    <ref id="bsdf" name="bsdf"/>
</shape>

<bsdf type="bumpmap" id="bsdf">
    <texture name="arbitrary" type="checkerboard"/>
    <bsdf type="diffuse"/>
    <float name="scale" value="0.5"/>
</bsdf>

</scene>
