# pathtracer: filled in by its issue
