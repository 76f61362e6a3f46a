from ripna_events.engines.queue import EventQueue as EventQueue
