# Paper 003's setting (A.6): dim 512, chunk 100, SigLIP2 text tower with DoRA, TSA and BCA, ImageNet
# ResNet-18. Needs the text model and the ResNet weights locally (or a hub connection); meant for GPUs.
defaults:
  - act
  - _self_
chunk_size: 100
n_action_steps: 100
dim_model: 512
dim_feedforward: 3200
n_encoder_layers: 4
n_vae_encoder_layers: 4
vision:
  weights: imagenet
text:
  name_or_path: google/siglip2-base-patch16-224
