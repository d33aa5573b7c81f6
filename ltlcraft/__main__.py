"""`python -m ltlcraft`: the same entry point as the console script."""
from ltlcraft.cli import entrypoint

entrypoint()
