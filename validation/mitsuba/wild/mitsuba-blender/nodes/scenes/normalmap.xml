<scene version="2.1.0">

<shape type="sphere">
    <ref id="bsdf" name="bsdf"/>
</shape>

<bsdf type="normalmap" id="bsdf">
    <texture name="normalmap" type="bitmap">
        <boolean name="raw" value="true"/>
        <string name="filename" value="textures/blank.png"/>
    </texture>
    <bsdf type="diffuse"/>
</bsdf>

</scene>
