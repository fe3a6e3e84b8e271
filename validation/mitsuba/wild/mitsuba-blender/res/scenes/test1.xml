<scene version="2.1.0">

<!-- Defaults, these can be set via the command line: -Darg=value -->

	<default name="spp" value="4"/>
	<default name="resx" value="1280"/>
	<default name="resy" value="720"/>

<!-- Camera and Rendering Parameters -->

	<integrator type="moment">
		<integrator type="path">
			<integer name="max_depth" value="2"/>
		</integrator>
	</integrator>
	<sensor type="perspective">
		<string name="fov_axis" value="x"/>
		<float name="fov" value="39.597755"/>
		<float name="near_clip" value="0.100000"/>
		<float name="far_clip" value="100.000000"/>
		<transform name="to_world">
			<rotate x="1" angle="-153.5592908827048"/>
			<rotate y="1" angle="-46.691938147394204"/>
			<rotate z="1" angle="-179.999991348578"/>
			<translate value="7.358891 4.958309 6.925791"/>
		</transform>
		<sampler type="independent">
			<integer name="sample_count" value="$spp"/>
			<integer name="seed" value="0"/>
		</sampler>
		<film type="hdrfilm">
			<integer name="width" value="$resx"/>
			<integer name="height" value="$resy"/>
			<rfilter type="box"/>
		</film>
	</sensor>

<!-- Materials -->

	<bsdf type="twosided" id="mat-Material">
		<bsdf type="principled">
			<rgb value="0.800000 0.800000 0.800000" name="base_color"/>
			<float name="specular" value="0.500000"/>
			<float name="spec_tint" value="0.000000"/>
			<float name="spec_trans" value="0.000000"/>
			<float name="metallic" value="0.000000"/>
			<float name="anisotropic" value="0.000000"/>
			<float name="roughness" value="0.400000"/>
			<float name="sheen" value="0.000000"/>
			<float name="sheen_tint" value="0.500000"/>
			<float name="clearcoat" value="0.000000"/>
			<float name="clearcoat_gloss" value="0.173205"/>
		</bsdf>
	</bsdf>

<!-- Emitters -->

	<emitter type="point">
		<point name="position" x="4.076245307922363" y="5.903861999511719" z="-1.0054539442062378"/>
		<rgb value="79.577469 79.577469 79.577469" name="intensity"/>
	</emitter>

<!-- Shapes -->

	<shape type="ply">
		<string name="filename" value="meshes/Cube.ply"/>
		<boolean name="face_normals" value="true"/>
		<ref id="mat-Material" name="bsdf"/>
	</shape>
</scene>
