from django.apps import AppConfig
from django.core.signals import setting_changed


class TasksConfig(AppConfig):
    name = "evalsite.tasks"
    label = "tasks"
    verbose_name = "Task kinds"

    def ready(self):
        setting_changed.connect(_kinds_setting_changed)


def _kinds_setting_changed(*, setting, **kwargs):
    if setting == "EVALSITE_TASK_KINDS":
        from evalsite.tasks import KINDS

        KINDS.reload()
