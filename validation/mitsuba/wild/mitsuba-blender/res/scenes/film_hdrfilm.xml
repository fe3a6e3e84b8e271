<scene version="2.1.0">

    <sensor type="perspective">
        <film type="hdrfilm">
            <integer name="width" value="1280" />
            <integer name="height" value="720" />
            <string name="file_format" value="openexr" />
            <string name="pixel_format" value="rgba" />
            <string name="component_format" value="float32" />
            <boolean name="high_quality_edges" value="false" />
        </film>
    </sensor>

</scene>
