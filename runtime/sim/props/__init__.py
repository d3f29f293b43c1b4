"""The prop library: one builder per object family, instances as data."""
