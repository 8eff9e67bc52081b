"""Airspace: keep-out and keep-in zones a route must respect (issue 23), their request keys
and files (``parse``), and the exact horizontal and vertical distance of every leg to them
(``distance``). Layer: beside ``terrain`` (it knows geometry, not missions)."""
