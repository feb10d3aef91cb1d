"""The HTML report of a campaign's run directory: :mod:`.reader` reads and checks the directory,
:mod:`.html` writes the sections, :mod:`.build` draws the figures and puts the page together."""
