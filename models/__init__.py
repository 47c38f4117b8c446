"""Policies (ACT, π-style), their shared building blocks, export and the inference wrapper."""
