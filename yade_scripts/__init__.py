"""YADE-side scripts (run inside YADE's own Python: stdlib, numpy and yade only)."""
