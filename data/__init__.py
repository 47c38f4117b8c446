"""Demonstration data: the built-in tabletop simulator, collection, segmentation and triplets."""
