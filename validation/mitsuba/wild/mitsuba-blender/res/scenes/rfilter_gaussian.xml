<scene version="2.1.0">

    <sensor type="perspective">
        <rfilter type="gaussian">
            <float name="stddev" value="1.5" />
        </rfilter>
    </sensor>

</scene>
