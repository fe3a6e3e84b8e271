<scene version="2.1.0">

<shape type="sphere">
    <ref id="bsdf" name="bsdf"/>
</shape>

<bsdf type="roughconductor" id="bsdf">
    <string name="material" value="Ag"/>
    <rgb name="specular_reflectance" value="0.9, 0.9, 0.9"/>
    <string name="distribution" value="ggx"/>
    <float name="alpha" value="0.7"/>
    <boolean name="sample_visible" value="false"/>
</bsdf>

</scene>
