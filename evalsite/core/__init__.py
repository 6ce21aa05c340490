"""Site-wide pieces: health check, the API error hierarchy, the demo set-up."""
