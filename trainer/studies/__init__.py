"""Headless experiments of the dissertation (step responses of Appendix A4.2, ...)."""
