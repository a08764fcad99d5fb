"""Shared fixtures: a private, empty solver cache per test session."""
import os
import tempfile

os.environ.setdefault("FLUTTER_CACHE_DIR", tempfile.mkdtemp(prefix="flutter-cache-"))
