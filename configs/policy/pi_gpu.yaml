# A GPU setting of the π-style policy: SigLIP (So400m, 224 px) as the vision tower and SmolLM2-360M as the
# language model (the SmolVLA pairing), both frozen with DoRA adapters; π0's chunk of 50 and expert width.
# Needs both checkpoints locally or in the HF cache (nothing is downloaded at run time).
defaults:
  - pi
  - _self_
chunk_size: 50
n_action_steps: 50
vision:
  name_or_path: google/siglip-so400m-patch14-224
  mode: dora
language:
  name_or_path: HuggingFaceTB/SmolLM2-360M
  mode: dora
  max_length: 48
  # SmolVLA reads the middle of its VLM (it also drops the upper layers; here they still run).
  hidden_layer: 16
expert:
  dim: 512
  n_layers: 8
  n_heads: 8
  dim_feedforward: 2048
