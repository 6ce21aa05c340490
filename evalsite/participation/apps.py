from django.apps import AppConfig


class ParticipationConfig(AppConfig):
    name = "evalsite.participation"
    label = "participation"
    verbose_name = "Participants and responses"
