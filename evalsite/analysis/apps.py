from django.apps import AppConfig


class AnalysisConfig(AppConfig):
    name = "evalsite.analysis"
    label = "analysis"
    verbose_name = "Analysis"

    def ready(self):
        from evalsite.analysis.stopping import on_session_finished
        from evalsite.participation.signals import session_finished

        session_finished.connect(on_session_finished, dispatch_uid="analysis-stopping")
