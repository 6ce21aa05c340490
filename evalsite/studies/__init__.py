"""Systems, sentences, stimuli, studies and their items; the declared task kinds."""
