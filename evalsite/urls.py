from django.contrib import admin
from django.urls import include, path

from evalsite.core import views as core_views
from evalsite.participation import views as participation_views
from evalsite.studies import media

admin.site.site_header = "Expressive VTTS — study administration"
admin.site.site_title = "Expressive VTTS"
admin.site.index_title = "Studies, stimuli and results"

urlpatterns = [
    path("healthz", core_views.healthz, name="healthz"),
    path("admin/", admin.site.urls),
    path("api/v1/", include("evalsite.participation.urls")),
    path("s/<slug:slug>/", participation_views.study_page, name="study-page"),
    path("studies/", include("evalsite.analysis.urls")),
    path("media/s/<str:public_id>", media.stimulus_media, name="stimulus-media"),
]

handler404 = "evalsite.core.views.not_found"
handler500 = "evalsite.core.views.server_error"
