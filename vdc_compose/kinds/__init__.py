"""One module per subsystem kind, all implementing the protocol in ``protocol.py``."""
