from django.urls import path

from evalsite.participation import api

urlpatterns = [
    path("openapi.json", api.openapi, name="openapi"),
    path("studies/<slug:slug>/sessions", api.sessions_create, name="api-sessions"),
    path("sessions/<str:token>/next", api.session_next, name="api-next"),
    path("sessions/<str:token>/responses", api.session_responses, name="api-responses"),
    path("sessions/<str:token>/complete", api.session_complete, name="api-complete"),
    path("sessions/<str:token>/events", api.session_events, name="api-events"),
]
