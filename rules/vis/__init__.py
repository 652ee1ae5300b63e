"""VIS rules: checks on posed (skinned) geometry."""
