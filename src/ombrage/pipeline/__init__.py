"""The stages of a frame, in order: vertex -> clipping -> raster -> shading."""
