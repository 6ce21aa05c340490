"""The embedded demo: the default actor's stimuli, the paper's three studies over them
(``build``), and the commands that build, set up and crowd them. The top floor: it may use every
other app, and none uses it."""
