"""morvarid_bathy: the survey product (georeferenced soundings, TPU, flags, grids).

Pure modules (no rclpy): ``vessel`` (the vessel file), ``georef``, ``soundspeed``,
``vertical``, ``uncertainty``, ``s44``, ``qc``, ``grid``, ``pipeline``, ``products``.
``morvarid bathy`` (morvarid_report.bathy) reads bags and writes the products.
"""
