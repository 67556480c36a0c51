"""The Argos robot's side of the tools: its scenarios (:mod:`pcbl.argos.scenarios`,
judged with :mod:`pcbl.trajectory` where headings are commanded) and their pictures
(:mod:`pcbl.argos.pictures`: trajectory plot, snapshots, animation)."""
