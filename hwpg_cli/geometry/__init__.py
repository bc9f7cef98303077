"""The one home of hwpg's geometry: convex polygons (one hull, one tolerance) and rotations (scipy)."""
