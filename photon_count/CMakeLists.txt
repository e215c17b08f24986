# photon_count: filled in by its issue
