"""Where the rasters come from: OSM streets and land use, population, elevation.

Every reader returns plain GeoDataFrames or arrays; nothing here knows about tiles.
"""
