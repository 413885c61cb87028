"""Residency: which tiles of which mip levels a frame needs (sampler feedback, tiled resources), docs/residency.md."""

from sampling.residency.budget import POLICIES, Budget
from sampling.residency.feedback import KINDS, NOT_REQUESTED, feedback
from sampling.residency.footprint import GRANULARITIES, TextureFootprint, footprint
from sampling.residency.layout import FORMATS, TILE_BYTES, TILE_SHAPES, ChainLayout
from sampling.residency.render import ResidencyRender, render
from sampling.residency.tiles import PACKED, TileSet, tiles

__all__ = ["FORMATS", "GRANULARITIES", "KINDS", "NOT_REQUESTED", "PACKED", "POLICIES", "TILE_BYTES", "TILE_SHAPES",
           "Budget", "ChainLayout", "ResidencyRender", "TextureFootprint", "TileSet", "feedback", "footprint", "render",
           "tiles"]
