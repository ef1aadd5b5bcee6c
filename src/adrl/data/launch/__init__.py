"""The shipped launch files (also at the top level as launch/, a link here): `adrl demo` runs box_pushing.yaml."""

__all__: list[str] = []
