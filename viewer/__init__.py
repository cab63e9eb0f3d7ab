"""The interactive viewer (installed as lsao_gl.viewer; run ``lsao-view``)."""
