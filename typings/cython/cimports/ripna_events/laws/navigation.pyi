from ripna_events.laws.navigation import navigate as navigate
