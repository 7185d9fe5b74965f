"""The safety layer: what keeps any design's robot clear of what its lidar sees."""
