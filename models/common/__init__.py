"""Building blocks shared by the policies: `vision` (ResNet-18 + TSA), `text` (DoRA text encoder), `fusion` (BCA).

Import from the submodules: importing `text` loads transformers and peft, which the vision-only code does not need.
"""
