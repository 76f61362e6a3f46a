"""The tests of ripna_events, and the encounters and oracles they share."""
