"""The browser lab: the ONLY package that imports viser."""
