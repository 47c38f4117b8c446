"""`stage=fit`'s data: the training set of action chunks, with the views, augmentation and localisation targets.

    dataset.py        ChunkDataset and train_val_datasets: what the training loop reads
    config.py         fit.data.* (TrainingSetConfig) and its check
    chunk_columns.py  the tabular side: per frame its state, action chunk, padding, task and sub-task
    frame_cache.py    the pixels: every frame decoded once into RAM (or per sample)
    views.py          which cameras and views a training set has, and the per-sample view draw
    sample_views.py   per-sample image work: the triplet views from masks, focus masks, random shift
    focus_targets.py  the localisation targets from stage=segment's masks and the true positions
    episode_split.py  the training / validation split by whole episodes
    stats.py          normalisation statistics in lerobot's format

Made from: a LeRobotDataset (collect's, or anyone's) and, where there is one, stage=segment's output beside it, or a
written triplets dataset (data/triplets/). Read by: train/loop.py.
"""
