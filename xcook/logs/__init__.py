"""Recorded episodes: the log schema with its reader and writer (``schema``), and importers of
public human data (``overcooked``)."""
