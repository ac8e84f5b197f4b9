"""From particles to numbers: dump readers, block statistics and per-scene summaries."""
