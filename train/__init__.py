"""The pipeline's entry point (`python -m train`), stage dispatch, and (later) the one training loop."""
