from ripna_events.geometry.views import LawView as LawView
from ripna_events.geometry.views import Search as Search
from ripna_events.geometry.views import View as View
from ripna_events.geometry.views import _FunctionView as _FunctionView
from ripna_events.geometry.views import _RelativeView as _RelativeView
from ripna_events.geometry.views import law_view as law_view
