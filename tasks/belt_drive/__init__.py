"""The belt_drive task."""
