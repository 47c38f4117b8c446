"""`stage=collect`'s room: demonstrations from the tabletop's scripted expert, written as a LeRobotDataset v3.

    demonstrations.py  collect_demonstrations(out, CollectConfig, EnvConfig): the episodes, their sidecar, the sheet
    writer.py          our wrappers around lerobot's dataset writer (every stage that writes a dataset uses them)
    language.py        the sub-task instructions in lerobot's own `language_persistent` column
    contact_sheet.py   a PNG of a few frames per camera with the ground-truth masks overlaid

Made from: the simulator (data/sim/). Read by: segment, triplets and fit, through the dataset on disk.
"""
