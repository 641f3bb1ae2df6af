"""The feasibility graph: verified postures (nodes) and primitives (edges), seed 002 §4."""
