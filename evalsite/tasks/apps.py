from django.apps import AppConfig


class TasksConfig(AppConfig):
    name = "evalsite.tasks"
    label = "tasks"
    verbose_name = "Task kinds"
