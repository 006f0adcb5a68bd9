"""The online user-study system: ``xcook serve`` (the game in the browser) and ``xcook export``."""
