"""XAS rules: across assets (clips played on the skinned models that share their rig)."""
