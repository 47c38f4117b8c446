"""The triplets' room (paper 002 §3): full / masked / crop views of a frame, object-aware instructions and seed
captions, and the appearance augmentation that keeps the named objects as they are.

    build.py           stage=triplets: the views dataset written from DIR/segment (and its TripletsConfig)
    index.py           which segment episode each written triplets episode was made from
    views.py           the masked view and the object crop of one frame
    augment.py         stage=triplets' extra augmented frames (background, distractors, exemplars)
    sample_augment.py  fit's per-sample augmentation in memory (fit.data.augment): background, table, distractors,
                       photometric, geometric; what a frame looks like changes, never what it shows
    captions.py        seed captions from the scene graph
    scene_graph.py     the objects, the gripper and their spatial relations in one frame
    preview.py         a PNG grid of the views of sampled frames with their instruction and caption

Made from: stage=segment's output (data/segment/). Used by: stage=triplets, and fit's training set (data/training/),
which derives the same views and augmentation in memory.
"""
