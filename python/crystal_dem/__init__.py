"""Python side of the crystal-bond DEM extension: reference data, cubic-tensor analysis,
YADE scene helpers. Modules that need YADE (yadescene) import it lazily."""
