"""The recorded example sessions shipped with hrc_bridge (package data; see README.md here)."""
