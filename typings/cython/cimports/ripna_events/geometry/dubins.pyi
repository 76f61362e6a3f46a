from ripna_events.geometry.dubins import plan as plan
