"""The validation campaign (`bedload validate`): the stages that run engines, cross-checks
and analyses into one output directory (stages.py, with the known answers of its
work-precision stage), the committed summary of what they wrote (summary.py), and the
check of a campaign's report against its own tables (check.py). bedload.report reads the
files these write and renders them; it imports nothing of this package."""
