"""Every figure bellerophon draws, one module per family: :mod:`.flight` (a launcher's nominal
flight), :mod:`.aircraft`, :mod:`.loops` (TVC-loop margins, Bode, Nichols, pole maps),
:mod:`.campaign` (a campaign's histograms, insertion scatter, fans, tornado), :mod:`.sweep` and
:mod:`.footprint`; :mod:`.common` holds the figure factory, labels and the PNG writer."""
