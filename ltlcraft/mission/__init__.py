"""The robots' world as data: mission specs, the product with the workspace, plans."""
