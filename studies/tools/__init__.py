"""Development tools, not run by the package or the studies (e.g. regenerating the close-packing table)."""
