<scene version="2.1.0">
</scene>
