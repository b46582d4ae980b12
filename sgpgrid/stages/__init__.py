"""The stages that fill a workspace store, chunk by chunk and resumable: ``evaluate`` (cell
states), ``label`` (face-connected components) and ``clearance`` (distance to the boundary);
the pipeline that chains them, and verification of a store's integrity."""
