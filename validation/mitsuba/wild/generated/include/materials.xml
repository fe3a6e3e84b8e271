<scene version="3.0.0">
    <bsdf type="roughplastic" id="orange">
        <rgb name="diffuse_reflectance" value="0.8, 0.35, 0.1"/>
        <float name="alpha" value="0.15"/>
    </bsdf>
</scene>
