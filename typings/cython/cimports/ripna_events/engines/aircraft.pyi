from ripna_events.engines.aircraft import AircraftWork as AircraftWork
