"""The desired-trajectory publisher and the model-based feed-forward node."""
