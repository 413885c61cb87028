"""Scenes, cameras and ray differentials: per-pixel texture footprints from real geometry."""
