"""The scenario definition: the scenario file schema, roads, gated courses and sensors."""
