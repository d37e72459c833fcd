"""Route-based placement (Montelo & Chen): scenarios, route heat maps, the min-max objective."""
