"""The reach task."""
