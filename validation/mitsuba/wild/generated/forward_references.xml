<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="wall" value="0.7, 0.7, 0.7"/>
    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, -4.5, 1" target="0, 0, 1" up="0, 0, 1"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="64"/>
            <integer name="height" value="64"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="2"/></transform>
        <ref id="walls"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="2"/><rotate x="1" angle="90"/><translate y="2" z="1"/></transform>
        <ref id="walls"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.5" y="0.3" z="0.45"/><float name="radius" value="0.45"/>
        <ref id="orange"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.5"/><rotate x="1" angle="180"/><translate z="2.4"/></transform>
        <ref id="lamp"/>
        <ref id="black"/>
    </shape>
    <include filename="include/materials.xml"/>
    <bsdf type="diffuse" id="walls"><rgb name="reflectance" value="$wall"/></bsdf>
    <bsdf type="diffuse" id="black"><rgb name="reflectance" value="0"/></bsdf>
    <emitter type="area" id="lamp"><rgb name="radiance" value="15"/></emitter>
</scene>
