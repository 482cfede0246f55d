"""The paint process: the panel's frame, the coats a program lays down and their figures (DESIGN.md 7)."""
